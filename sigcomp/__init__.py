"""sigcomp: test signals (OATSP, log sweep) and Aoshima's signal-compression method."""
