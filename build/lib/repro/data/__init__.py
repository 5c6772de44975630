"""The data layer (section 2.2): generators, datasets on disk, the authors' sets, map files and
map statistics. numpy and scipy; never TensorFlow. Imports only ``repro.core`` below it.
"""
