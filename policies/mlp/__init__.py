"""A proprioceptive MLP policy: the small behaviour-cloning reference for the rows a policy can
act on from proprio alone (Go1), and a no-vision floor where there are cameras too (ALOHA)."""
