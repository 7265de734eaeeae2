"""The interactive viewer: a moderngl-window shell (window.py) over the render core.

Pure parts (orbit camera, key map, state machine) import no window or GL code; window.py is
the only module that imports moderngl-window, and nothing on the headless paths imports it.
"""
