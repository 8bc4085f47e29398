"""gaframe-novelty: engines that see more than the fitness (behaviour descriptors), for sparse rewards."""
