"""Framework-free numerical kernels of the locomotion system: the rigid body, the ideal
controllers, the terrain and friction, the force program and its solver. Plain numpy,
scipy and highspy; nothing here imports the block framework."""
