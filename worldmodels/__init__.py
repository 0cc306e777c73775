"""World models shipped with prism-plan: memory-only, the centre-prior control, the GAN."""
