"""porofilm: porous scaffolds that steer biofilm growth."""

__version__ = "0.1.0"
