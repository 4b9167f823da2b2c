"""The commands wing: the command line and the tools behind it, on top of every other wing.

    cli.py        argument parsing and exit codes       options.py   the options that shape a scene
    info.py       `clshade info`                         frames.py    `--frames` ranges and names
    check.py      `clshade check`                        report.py    `clshade report`
    plots.py      the report's and fog-plot's figures    preview.py   the pyvista preview
    probe_child.py  the probe's child: one vector width built and checked against the reference
"""
