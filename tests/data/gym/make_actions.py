# Writes the fixed action files of this folder: 200 rows per robot, each value
# uniform in [-1, 1] from Python's Mersenne Twister with the seed below.
import random

for name, dim, seed in [("hopper", 3, 1), ("half-cheetah", 6, 2), ("ant", 8, 3)]:
    rng = random.Random(seed)
    with open(f"{name}-actions.csv", "w") as f:
        f.write(",".join(f"a{i}" for i in range(dim)) + "\n")
        for _ in range(200):
            f.write(",".join(repr(rng.uniform(-1.0, 1.0)) for _ in range(dim)) + "\n")
