from gaitflow.cli import main

raise SystemExit(main())
