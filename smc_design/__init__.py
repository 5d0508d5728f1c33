"""smc_design: SCARA plant and simulator, existence-condition gain design, controllers, validation."""
