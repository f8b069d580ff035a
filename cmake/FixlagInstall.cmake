# Placeholder: install rules and the package config come with the foundation work.
