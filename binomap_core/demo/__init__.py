"""Demonstration folders: the format (``demo.json`` + frames + hand joints), its loader and writer."""
