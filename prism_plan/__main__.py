from prism_plan.cli import main

main(prog_name="prism-plan")
