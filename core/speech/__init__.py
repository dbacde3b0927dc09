"""Offline speech recognition of the guide's words (pocketsphinx) and how to read them.

``recognizer`` decodes 16 kHz mono PCM with a language model built from the parser's phrase
set and the session's vocabulary (``language_model``), falling back to the general English
model; ``transcript`` holds the n-best with confidences and picks the alternative the parser
understands; ``audio`` reads and checks clips; ``synthesis`` speaks text with espeak-ng for
tests, benchmarks and sample tours; ``benchmark`` measures all of it.
"""
