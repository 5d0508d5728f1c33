"""smcid.data: the robot parameter files and example trajectory shipped with smcid."""
