"""aardock: probe-and-drogue autonomous aerial refuelling docking simulation and control."""

__version__ = "0.1.0"
