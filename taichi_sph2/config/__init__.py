"""Configuration: the only place that reads a Hydra/OmegaConf config."""
