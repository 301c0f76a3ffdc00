"""Floor plans: the YAML format, loading, validation, generation and ground truth."""
