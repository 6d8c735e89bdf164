from slgail_paper.reproduce.cli import main

main()
