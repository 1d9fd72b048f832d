"""The PyQt5 workbench: the only package that imports Qt; its widgets are views over plain-Python models."""
