"""MuJoCo world, vehicle, wind and drag, virtual gimbal, off-screen renderer."""
