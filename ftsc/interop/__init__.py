"""Bridges between ftsc and other Python control tools (optional extras).

- :mod:`ftsc.interop.control`: python-control (``pip install 'ftsc[control]'``).
"""
