"""longtake: a MuJoCo testbed for autonomous aerial long takes."""
__version__ = "0.1.0"
