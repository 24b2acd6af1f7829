"""Training and ONNX export of scenewalk's networks; reads the dataset `scenewalk dataset build` writes."""
