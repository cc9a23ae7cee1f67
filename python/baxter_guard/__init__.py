"""baxter_guard."""
