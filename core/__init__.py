"""The mapping engine and everything it reads: imports numpy, gtsam, opencv, pydantic at most."""
