"""The device layer: grid, A*, reconstruction, metrics and the LiteRT runtime.

numpy and ``ai_edge_litert`` only (plus ``repro.config`` and ``repro.files``): a robot runs
these modules without TensorFlow, and a test imports all of them with TensorFlow blocked.
"""
