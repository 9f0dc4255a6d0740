"""Motion: clips, skeleton FK, retargeting, importers, the shipped library, gestures, text."""
