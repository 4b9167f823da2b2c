"""SceneError: a scene that cannot be rendered as written (docs/spec.md §6); DeviceError: an
OpenCL device that cannot run a stage (the CLI prints either as one line)."""


class SceneError(Exception):
    """Names the file, the prim and the attribute, so the CLI can print one clear line."""

    def __init__(self, file: str, prim: str, attribute: str, message: str):
        self.file, self.prim, self.attribute, self.message = file, prim, attribute, message
        super().__init__(str(self))

    def __str__(self) -> str:
        where = ":".join(x for x in (self.file, self.prim) if x)
        if self.attribute:
            where += f".{self.attribute}" if self.prim else f":{self.attribute}"
        return f"{where}: {self.message}" if where else self.message


class DeviceError(RuntimeError):
    """A device, width or build that cannot run: one line naming the device (and the stage),
    with a hint (another --device, another CLSHADE_VECTOR_WIDTH)."""
