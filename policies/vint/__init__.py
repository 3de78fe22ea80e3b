"""A ViNT-like navigation policy (Shah et al. 2023): the paper's best prior method on LoCoBot and
the Tello. A context of observations and the goal image in, normalised waypoints and the temporal
distance to the goal out; the distance head also localises the robot on the topological map."""
