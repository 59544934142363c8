"""gaitflow: block diagrams for legged locomotion (Kokkevis, Metaxas & Badler 1995)."""
__version__ = "0.1.0"
