from ddarm.cli.app import main

main()
