"""The paper's studies (device, fits, seismic, controllers, model forms), each writing result files, and the
inputs and provenance they share."""
