"""smcid._common: what every smcid package shares (errors, atomic file writes, JSON reading)."""
