"""Simulation assets and models: the object library (`objects`) and its adversarial meshes."""
