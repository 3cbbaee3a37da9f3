"""The hybrid delay integrator."""
