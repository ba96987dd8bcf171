"""Examples users copy: a plug-in algorithm for ``smembed train --algo module:Class``."""
