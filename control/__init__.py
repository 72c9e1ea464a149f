"""Controllers: virtual heading model, undersampled MPC, NMFC, position/attitude cascade, PSO (Sec. IV-V)."""
