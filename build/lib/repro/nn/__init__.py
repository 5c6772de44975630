"""The network layer (section 2.3): model, training, Keras inference, TFLite export, shipping.
The only layer that imports TensorFlow; it imports ``repro.data`` and ``repro.core`` below it.
"""
