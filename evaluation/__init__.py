"""Offline evaluation of pantomime on people: fixed splits, a varied people generator, scoring.

Sits above every product package (it may import ``service``); nothing in the product imports
it. Every number it produces names the data, subjects and seeds behind it.
"""
