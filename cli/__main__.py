from mrptmd.cli import main

raise SystemExit(main())
