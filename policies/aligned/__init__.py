"""The aligned-action policy after Yang et al. 2024, the paper's cross-embodiment comparison
(figure 5): navigation and manipulation in one action space, one camera view at a time, one
head for both."""
