from hospital_fleet.cli import main

raise SystemExit(main())
