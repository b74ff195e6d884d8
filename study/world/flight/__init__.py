"""Flight: the JSBSim aircraft and the kinematic reference behind one ``Vehicle`` protocol, the property catalog,
the rate autopilot, path guidance, geodesy, the MIT LL track follower and the trim envelopes."""
