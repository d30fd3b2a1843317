from svlight.cli import app

app()
