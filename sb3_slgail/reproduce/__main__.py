from sb3_slgail.reproduce.cli import main

main()
