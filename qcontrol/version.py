"""The toolbox's version, in a module of its own so the command lines can print it without
importing the package face (and the libraries behind it).

Examples
--------
>>> from qcontrol.version import __version__
>>> __version__.count(".")
2
"""

__version__ = "0.1.0"
