"""The browser GUI (viser) of the posture explorer. No physics here: it calls the core API and draws."""
