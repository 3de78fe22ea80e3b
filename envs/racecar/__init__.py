"""MIT racecar (a GNM stand-in, data only): Ackermann-steered navigation on a track."""
