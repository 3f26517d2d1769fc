"""Genotypes, SAGA, fitness, the episode runner and the generation loop."""
