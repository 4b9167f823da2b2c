"""clshade: the classic lighting model, exactly and fast, on any OpenCL device."""

__version__ = "0.1.0"
