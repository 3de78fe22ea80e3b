"""ACT (Zhao et al. 2023, action chunking with transformers): the paper's best prior method on
ALOHA. A CVAE over the 100-step action chunk, conditioned on the three cameras and the joints."""
