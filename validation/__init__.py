"""Numbers from the generated model: parameter checking now, fits and studies as they are added."""
