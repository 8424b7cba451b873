"""Simulator harness of lafm: MetaWorld demos (LeRobot v3.0) and MetaWorld/LIBERO evaluation
through `lafm serve` with the real `openpi-client`."""
