//! celhull: bake inverted-hull outlines into glTF assets.
