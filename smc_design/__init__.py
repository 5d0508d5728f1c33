"""smc_design: SCARA plant, simulator, existence-condition gains, controllers, validation."""
