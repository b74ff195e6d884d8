"""Standard airspace encounters: the MIT Lincoln Laboratory uncorrelated encounter models, sampled natively."""
