"""The Mamdani fuzzy system of the TDE-Fuzzy compensator, ROS-free (numpy only)."""
