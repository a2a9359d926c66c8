"""Process set-up shared by the nodes of the workspace (executors, SIGINT/SIGTERM), tests."""
