"""ssargsim: a MuJoCo closed-loop benchmark for grasping in adjacent and stacked piles."""

__version__ = "0.1.0"
