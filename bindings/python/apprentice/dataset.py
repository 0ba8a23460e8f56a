"""Datasets: demonstrations from numpy arrays and lengths, or a dataset folder."""

from apprentice._apprentice import Dataset

__all__ = ["Dataset"]
