"""Contact mechanics as LIGGGHTS 3.8 computes it: kinematics, normal and tangential forces."""
