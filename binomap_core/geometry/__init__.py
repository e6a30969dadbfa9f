"""Geometry shared by perception and the three stages."""
