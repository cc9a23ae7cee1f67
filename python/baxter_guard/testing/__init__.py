"""Test oracles: the numpy reference implementation of the pipeline and analytic scenes with exact
depth images and distances. The tests check the core against them; `bench` times the reference."""
