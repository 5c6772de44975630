"""The device layer: grid, A*, reconstruction, metrics, the LiteRT runtime and TFLite Micro.

numpy, ``ai_edge_litert`` and ``tflite_micro`` only (plus ``repro.config`` and ``repro.files``): a robot runs
these modules without TensorFlow, and a test imports all of them with TensorFlow blocked.
"""
