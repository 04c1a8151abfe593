"""Channel layout of the raw DOG planes as stored in dataset shards (same order as core/grid)."""

OCC_MASS, FREE_MASS, VEL_X, VEL_Y, VAR_VX, VAR_VY, COV_VXY = range(7)
NUM_CHANNELS = 7
CHANNEL_NAMES = ("occ_mass", "free_mass", "vel_x", "vel_y", "var_vx", "var_vy", "cov_vxy")

# Per-cell classes (dog.v1.CellClass).
FREE_OR_UNKNOWN, STATIC, DYNAMIC = 0, 1, 2

# Occupied means pignistic occupancy BetP(O) >= this (DESIGN §4).
DEFAULT_OCCUPANCY_THRESHOLD = 0.7
