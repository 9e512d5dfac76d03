"""What the paper publishes, as data (``data/``) with its one loader (``registry``), Eq. 24 once (``eq24``), the
Tables 1-4 layout and the reduction (``layout``), and the computed verdicts and claims against it. Imports nothing
from the other rooms: data and small arithmetic only."""
