"""The scale building with the MR-PTMD on its roof: identification, simulation under a record, controllers,
earthquake records and synthetic motions."""
