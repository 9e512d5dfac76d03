"""What the paper publishes, as data (``data/``), and the computed verdicts and claims against it."""
