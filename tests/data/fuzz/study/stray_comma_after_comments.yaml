# a comment
# another
,
