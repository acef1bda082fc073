"""001's behaviour library: show objects, the layer stack, alive behaviours, motor filters."""
