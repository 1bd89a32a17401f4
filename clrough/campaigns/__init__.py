"""Built-in campaign files (TOML), loaded by name by ``clrough.campaign.load_campaign``."""
