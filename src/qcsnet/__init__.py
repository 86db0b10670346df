"""qcsnet: simulate satellite networks for quantum clock synchronization."""
__version__ = "0.1.0"
