"""Evaluation: the methods by name, replaying recordings through the guard, the quality metrics
against ground truth, the paper's Table 1 (`evaluate`), its figures, and the speed benchmark."""
